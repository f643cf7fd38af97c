"""Print the analytic accuracy figures of the OpenDRIVE engine (the tests assert the bounds).

Run: .venv/bin/python bench/xodr_geometry.py
"""

import math, warnings, numpy as np
from scipy.integrate import quad
from hdgis.errors import XodrWarning
from hdgis.xodr import parse_xodr
from hdgis.xodr.road import RoadGeometry
from hdgis.xodr.samples import lane_xml, single_road
def road(doc, eps=0.1, compat=False):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", XodrWarning)
        return RoadGeometry(parse_xodr(doc.encode()).roads[0], eps, compat)
for R in (20.0, 250.0, 3000.0):
    g = road(single_road(geometry=f'<arc curvature="{1/R}"/>', length=0.8*math.pi*R), 0.01)
    p = g.reference_line()[:, :2]; c = np.array([0, R]); m = 0.5*(p[1:]+p[:-1])
    print(f"arc R={R:g} eps=0.01: max chord deviation {(R-np.linalg.norm(m-c,axis=1)).max():.5f} m, {len(p)} vertices")
worst = 0
for k0, k1 in [(0.0, 0.02), (0.01, -0.03), (-0.05, -0.01)]:
    L, h = 120.0, 0.3
    g = road(single_road(geometry=f'<spiral curvStart="{k0}" curvEnd="{k1}"/>', length=L, x=10.0, y=-5.0, hdg=h))
    cd = (k1-k0)/L; hd = lambda s: h + k0*s + 0.5*cd*s*s
    xe = 10 + quad(lambda s: math.cos(hd(s)), 0, L, epsabs=1e-13, epsrel=1e-13)[0]
    ye = -5 + quad(lambda s: math.sin(hd(s)), 0, L, epsabs=1e-13, epsrel=1e-13)[0]
    e = g.ref_xy(np.array([L]))[0]; worst = max(worst, math.hypot(e[0]-xe, e[1]-ye))
print(f"clothoid end point vs Fresnel/quadrature: max error {worst:.2e} m")
L = 40.0
arc = '<paramPoly3 aU="0" bU="1" cU="0" dU="0" aV="0" bV="0" cV="0.002" dV="-0.00004" pRange="arcLength"/>'
norm = f'<paramPoly3 aU="0" bU="{L}" cU="0" dU="0" aV="0" bV="0" cV="{0.002*L**2}" dV="{-0.00004*L**3}" pRange="normalized"/>'
s = np.linspace(0, L, 101)
print(f"paramPoly3 arcLength vs normalized: max difference {np.abs(road(single_road(geometry=arc, length=L)).ref_xy(s)-road(single_road(geometry=norm, length=L)).ref_xy(s)).max():.2e} m")
doc = single_road(geometry='<arc curvature="0.01"/>', length=150.0, left=[lane_xml(2, 2.5), lane_xml(1, 3.25)], right=[lane_xml(-1, 3.5)])
g = road(doc); sec = g.road.sections[0]; s = g.border_samples(sec.lanes[2], 0.0, 150.0)
o2 = g.surface(sec, s, sec.lanes[2].outer_border(s)); o1 = g.surface(sec, s, sec.lanes[1].outer_border(s))
print(f"constant-width borders (2.5 m): max |distance - width| {np.abs(np.linalg.norm(o2-o1,axis=1)-2.5).max():.2e} m")
