<perception:Persons xmlns:perception="urn:hri:perception:1" stamp="0" seq="0" source="perception" frame="world"/>
