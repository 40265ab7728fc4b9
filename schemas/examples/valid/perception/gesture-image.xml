<perception:Gesture xmlns:perception="urn:hri:perception:1" stamp="1797000109.0" seq="140" source="perception" frame="world" kind="pointing" confidence="0.88" person="0" image_direction="2.3">
  <origin x="2.31" y="0.02" z="1.05"/>
  <direction x="-0.38" y="0.41" z="-0.83"/>
  <image_position u="142" v="223"/>
</perception:Gesture>
