<!-- expect: invalid: enumeration -->
<perception:Hand xmlns:perception="urn:hri:perception:1" stamp="1797000100.52" seq="3011" source="perception" frame="camera"><hand id="4" side="both" confidence="0.84"><centre u="118" v="140.5"/></hand></perception:Hand>
