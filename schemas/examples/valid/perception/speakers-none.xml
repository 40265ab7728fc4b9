<perception:Speakers xmlns:perception="urn:hri:perception:1" stamp="1797000100.48" seq="403" source="perception" frame="base"/>
