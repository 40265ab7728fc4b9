<!-- expect: invalid: minInclusive -->
<perception:Face xmlns:perception="urn:hri:perception:1" stamp="1797000100.52" seq="3011" source="perception" frame="camera"><face id="3" confidence="0.93" gaze="toward"><box u="145" v="52" width="-33" height="41"/></face></perception:Face>
