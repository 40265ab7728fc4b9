<!-- expect: invalid: This element is not expected -->
<perception:Hand xmlns:perception="urn:hri:perception:1" stamp="1797000100.52" seq="3011" source="perception" frame="camera">
  <hand id="0" side="unknown" confidence="0.5"><centre u="30" v="150"/></hand>
  <hand id="1" side="unknown" confidence="0.5"><centre u="65" v="150"/></hand>
  <hand id="2" side="unknown" confidence="0.5"><centre u="100" v="150"/></hand>
  <hand id="3" side="unknown" confidence="0.5"><centre u="135" v="150"/></hand>
  <hand id="4" side="unknown" confidence="0.5"><centre u="170" v="150"/></hand>
  <hand id="5" side="unknown" confidence="0.5"><centre u="205" v="150"/></hand>
  <hand id="6" side="unknown" confidence="0.5"><centre u="240" v="150"/></hand>
  <hand id="7" side="unknown" confidence="0.5"><centre u="275" v="150"/></hand>
  <hand id="8" side="unknown" confidence="0.5"><centre u="310" v="150"/></hand>
</perception:Hand>
