<!DOCTYPE qgis PUBLIC 'http://mrcc.com/qgis.dtd' 'SYSTEM'>
<qgis version="3.22.16-Białowieża" styleCategories="Symbology">
  <!-- hdgis point-cloud style, classes from hdgis/data/classes.toml -->
  <renderer type="classified" attribute="Classification" pointSize="2" pointSizeUnit="MM" pointSizeMapUnitScale="3x:0,0,0,0,0,0" maximumScreenError="0.3" maximumScreenErrorUnit="MM" pointSymbol="0" drawOrder2d="0">
    <categories>
      <category value="1" label="unknown" color="158,158,158,255" render="true"/>
      <category value="2" label="shoulder" color="140,140,120,255" render="true"/>
      <category value="4" label="vegetation" color="139,195,74,255" render="true"/>
      <category value="5" label="tree" color="27,122,46,255" render="true"/>
      <category value="6" label="building" color="214,39,40,255" render="true"/>
      <category value="11" label="driving" color="80,80,80,255" render="true"/>
      <category value="19" label="gantry" color="95,75,139,255" render="true"/>
      <category value="64" label="roadmark" color="255,255,255,255" render="true"/>
      <category value="65" label="parking" color="123,104,238,255" render="true"/>
      <category value="66" label="obstacle" color="255,127,14,255" render="true"/>
      <category value="67" label="streetLamp" color="255,215,0,255" render="true"/>
      <category value="68" label="barrier" color="160,82,45,255" render="true"/>
      <category value="69" label="trafficSign" color="30,144,255,255" render="true"/>
      <category value="70" label="pole" color="227,119,194,255" render="true"/>
      <category value="71" label="trafficLight" color="0,206,209,255" render="true"/>
      <category value="72" label="sidewalk" color="200,180,150,255" render="true"/>
      <category value="74" label="biking" color="180,80,80,255" render="true"/>
      <category value="75" label="median" color="110,140,80,255" render="true"/>
      <category value="76" label="crosswalk" color="240,240,180,255" render="true"/>
      <category value="78" label="otherLane" color="120,120,144,255" render="true"/>
      <category value="79" label="restricted" color="180,120,50,255" render="true"/>
      <category value="80" label="bidirectional" color="100,110,130,255" render="true"/>
      <category value="81" label="border" color="170,170,170,255" render="true"/>
      <category value="82" label="curb" color="220,220,220,255" render="true"/>
    </categories>
  </renderer>
  <blendMode>0</blendMode>
  <layerOpacity>1</layerOpacity>
</qgis>
