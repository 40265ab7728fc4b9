<!-- expect: invalid: maxInclusive -->
<perception:Gesture xmlns:perception="urn:hri:perception:1" stamp="1797000100.52" seq="812" source="perception" frame="base" kind="pointing" confidence="0.78" person="3"><target object="cup-2" probability="1.3"/></perception:Gesture>
