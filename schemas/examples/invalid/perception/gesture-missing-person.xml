<!-- expect: invalid: The attribute 'person' is required but missing -->
<perception:Gesture xmlns:perception="urn:hri:perception:1" stamp="1797000100.52" seq="812" source="perception" frame="base" kind="waving" confidence="0.66"/>
