<!-- expect: invalid: enumeration -->
<perception:Persons xmlns:perception="urn:hri:perception:1" stamp="1" seq="1" source="perception" frame="world"><person id="1" state="forgotten" azimuth="0.1" trusted="false" moving="false" last_seen="0.5"/></perception:Persons>
