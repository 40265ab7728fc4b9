<!-- expect: invalid: This element is not expected -->
<perception:Persons xmlns:perception="urn:hri:perception:1" stamp="1" seq="1" source="perception" frame="world"><forgotten id="2"/><person id="1" state="grounded" azimuth="0.1" trusted="true" moving="false" last_seen="0.5"/></perception:Persons>
