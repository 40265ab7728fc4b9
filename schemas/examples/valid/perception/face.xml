<perception:Face xmlns:perception="urn:hri:perception:1" stamp="1797000100.52" seq="3011" source="perception" frame="camera">
  <face id="3" confidence="0.93" gaze="toward">
    <box u="145" v="52" width="33" height="41"/>
    <position x="0.09" y="-0.31" z="2.05"/>
  </face>
  <face id="9" confidence="0.61" gaze="left">
    <box u="262" v="60" width="21" height="26"/>
  </face>
</perception:Face>
