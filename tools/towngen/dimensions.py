"""Where the town lies and how big its parts are (metres)."""

from __future__ import annotations

#: UTM 32N coordinates of the junction centre (a Braunschweig-like spot).
ORIGIN_E, ORIGIN_N = 604_000.0, 5_792_000.0
#: ETRS89 / UTM zone 32N as a PROJ string (the form OpenDRIVE 1.6 mandates).
GEO_REFERENCE = "+proj=utm +zone=32 +ellps=GRS80 +towgs84=0,0,0,0,0,0,0 +units=m +no_defs"
#: Elevation of the junction plateau (m above sea level, like Braunschweig).
Z_JUNCTION = 70.0
#: Half the side of the square junction area: the arms start/end this far from the centre.
JUNCTION_HALF = 12.0

W_DRIVING = 3.25   # lane width of every driving lane
W_CURB = 0.15      # curb stone
W_SIDEWALK = 2.5
W_BIKE = 1.85
W_PARKING = 2.3
W_STRIP = 3.0      # tree strip between curb and sidewalk (Lindenallee)
W_BORDER = 1.0     # hard strip outside the sidewalk on the outer side of the curve
H_CURB = 0.12      # height of curb, sidewalk and strips above the carriageway
DASH_WIDTH = 0.12  # German "Schmalstrich"
BOLD_WIDTH = 0.25  # German "Breitstrich" (bike lane boundary)
