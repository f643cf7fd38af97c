<?xml version="1.0" encoding="UTF-8"?>
<!-- hdgis classes (hdgis/data/classes.toml): 1 unknown, 2 shoulder, 4 vegetation, 5 tree, 6 building, 11 driving, 19 gantry, 64 roadmark, 65 parking, 66 obstacle, 67 streetLamp, 68 barrier, 69 trafficSign, 70 pole, 71 trafficLight, 72 sidewalk, 74 biking, 75 median, 76 crosswalk, 78 otherLane, 79 restricted, 80 bidirectional, 81 border, 82 curb -->
<CloudCompare>
 <ColorScale version="1">
  <Properties>
   <name>hdgis classes</name>
   <uuid>{2953b369-ea44-5b85-8414-75b86958954f}</uuid>
   <absolute>1</absolute>
   <minValue>0</minValue>
   <range>255</range>
  </Properties>
  <Data>
   <step r="158" g="158" b="158" pos="0"/>
   <step r="158" g="158" b="158" pos="0.002"/>
   <step r="158" g="158" b="158" pos="0.0058431372549"/>
   <step r="140" g="140" b="120" pos="0.00592156862745"/>
   <step r="140" g="140" b="120" pos="0.00976470588235"/>
   <step r="139" g="195" b="74" pos="0.0137647058824"/>
   <step r="139" g="195" b="74" pos="0.0176078431373"/>
   <step r="27" g="122" b="46" pos="0.0176862745098"/>
   <step r="27" g="122" b="46" pos="0.0215294117647"/>
   <step r="214" g="39" b="40" pos="0.0216078431373"/>
   <step r="214" g="39" b="40" pos="0.0254509803922"/>
   <step r="80" g="80" b="80" pos="0.0412156862745"/>
   <step r="80" g="80" b="80" pos="0.0450588235294"/>
   <step r="95" g="75" b="139" pos="0.0725882352941"/>
   <step r="95" g="75" b="139" pos="0.076431372549"/>
   <step r="255" g="255" b="255" pos="0.249058823529"/>
   <step r="255" g="255" b="255" pos="0.252901960784"/>
   <step r="123" g="104" b="238" pos="0.252980392157"/>
   <step r="123" g="104" b="238" pos="0.256823529412"/>
   <step r="255" g="127" b="14" pos="0.256901960784"/>
   <step r="255" g="127" b="14" pos="0.260745098039"/>
   <step r="255" g="215" b="0" pos="0.260823529412"/>
   <step r="255" g="215" b="0" pos="0.264666666667"/>
   <step r="160" g="82" b="45" pos="0.264745098039"/>
   <step r="160" g="82" b="45" pos="0.268588235294"/>
   <step r="30" g="144" b="255" pos="0.268666666667"/>
   <step r="30" g="144" b="255" pos="0.272509803922"/>
   <step r="227" g="119" b="194" pos="0.272588235294"/>
   <step r="227" g="119" b="194" pos="0.276431372549"/>
   <step r="0" g="206" b="209" pos="0.276509803922"/>
   <step r="0" g="206" b="209" pos="0.280352941176"/>
   <step r="200" g="180" b="150" pos="0.280431372549"/>
   <step r="200" g="180" b="150" pos="0.284274509804"/>
   <step r="180" g="80" b="80" pos="0.288274509804"/>
   <step r="180" g="80" b="80" pos="0.292117647059"/>
   <step r="110" g="140" b="80" pos="0.292196078431"/>
   <step r="110" g="140" b="80" pos="0.296039215686"/>
   <step r="240" g="240" b="180" pos="0.296117647059"/>
   <step r="240" g="240" b="180" pos="0.299960784314"/>
   <step r="120" g="120" b="144" pos="0.303960784314"/>
   <step r="120" g="120" b="144" pos="0.307803921569"/>
   <step r="180" g="120" b="50" pos="0.307882352941"/>
   <step r="180" g="120" b="50" pos="0.311725490196"/>
   <step r="100" g="110" b="130" pos="0.311803921569"/>
   <step r="100" g="110" b="130" pos="0.315647058824"/>
   <step r="170" g="170" b="170" pos="0.315725490196"/>
   <step r="170" g="170" b="170" pos="0.319568627451"/>
   <step r="220" g="220" b="220" pos="0.319647058824"/>
   <step r="220" g="220" b="220" pos="0.323490196078"/>
   <step r="220" g="220" b="220" pos="1"/>
   <label val="1"/>
   <label val="2"/>
   <label val="4"/>
   <label val="5"/>
   <label val="6"/>
   <label val="11"/>
   <label val="19"/>
   <label val="64"/>
   <label val="65"/>
   <label val="66"/>
   <label val="67"/>
   <label val="68"/>
   <label val="69"/>
   <label val="70"/>
   <label val="71"/>
   <label val="72"/>
   <label val="74"/>
   <label val="75"/>
   <label val="76"/>
   <label val="78"/>
   <label val="79"/>
   <label val="80"/>
   <label val="81"/>
   <label val="82"/>
  </Data>
 </ColorScale>
</CloudCompare>
