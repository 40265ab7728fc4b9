<!-- expect: invalid: is less than the minimum value allowed ('-1') -->
<perception:Gesture xmlns:perception="urn:hri:perception:1" stamp="1797000100.52" seq="812" source="perception" frame="base" kind="pointing" confidence="0.78" person="3"><origin x="1.72" y="0.31" z="1.12"/><direction x="-1.2" y="0.96" z="-1.28"/></perception:Gesture>
