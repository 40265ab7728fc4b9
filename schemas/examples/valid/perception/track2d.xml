<perception:Track2D xmlns:perception="urn:hri:perception:1" stamp="1797000100.52" seq="3011" source="perception" frame="camera">
  <track id="3" confidence="0.91" label="face">
    <ellipse u="161.5" v="72.25" scale_x="14.5" scale_y="18.75" skew="1.2"/>
    <box u="145" v="52" width="33" height="41"/>
  </track>
  <track id="4" confidence="0.84" label="hand_right">
    <ellipse u="118" v="140.5" scale_x="9.25" scale_y="12" skew="-3.4"/>
    <box u="106" v="126" width="25" height="29"/>
  </track>
  <track id="7" confidence="0.42">
    <ellipse u="204.75" v="151" scale_x="8" scale_y="10.5" skew="0"/>
  </track>
</perception:Track2D>
