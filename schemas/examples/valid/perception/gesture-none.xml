<perception:Gesture xmlns:perception="urn:hri:perception:1" stamp="1797000100.52" seq="813" source="perception" frame="base" kind="none" confidence="0" person="0"/>
