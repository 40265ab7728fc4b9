<!-- expect: invalid: Missing child element -->
<perception:Face xmlns:perception="urn:hri:perception:1" stamp="1797000100.52" seq="3011" source="perception" frame="camera"><face id="3" confidence="0.93" gaze="toward"/></perception:Face>
