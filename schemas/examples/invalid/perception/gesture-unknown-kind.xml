<!-- expect: invalid: enumeration -->
<perception:Gesture xmlns:perception="urn:hri:perception:1" stamp="1797000100.52" seq="812" source="perception" frame="base" kind="thumbs_up" confidence="0.66" person="3"/>
