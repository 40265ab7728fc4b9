<!-- expect: invalid: Missing child element -->
<perception:Hand xmlns:perception="urn:hri:perception:1" stamp="1797000100.52" seq="3011" source="perception" frame="camera"><hand id="4" side="right" confidence="0.84"><box u="106" v="126" width="25" height="29"/></hand></perception:Hand>
