<perception:Hand xmlns:perception="urn:hri:perception:1" stamp="1797000100.52" seq="3011" source="perception" frame="camera">
  <hand id="4" side="right" confidence="0.84" posture="point">
    <box u="106" v="126" width="25" height="29"/>
    <centre u="118" v="140.5"/>
    <position x="-0.12" y="0.04" z="1.71"/>
  </hand>
  <hand id="5" side="left" confidence="0.57">
    <centre u="196" v="171"/>
  </hand>
</perception:Hand>
