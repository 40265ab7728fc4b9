<!-- expect: invalid: The attribute 'trusted' is required but missing -->
<perception:Persons xmlns:perception="urn:hri:perception:1" stamp="1" seq="1" source="perception" frame="world"><person id="1" state="grounded" azimuth="0.1" moving="false" last_seen="0.5"/></perception:Persons>
