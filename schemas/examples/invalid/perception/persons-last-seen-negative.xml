<!-- expect: invalid: minInclusive -->
<perception:Persons xmlns:perception="urn:hri:perception:1" stamp="1" seq="1" source="perception" frame="world"><person id="1" state="memorized" azimuth="0.1" trusted="true" moving="false" last_seen="-1"/></perception:Persons>
