<oas:OasState xmlns:oas="urn:hri:oas:1" stamp="1797000100" seq="0" source="oas" state="ObjAlert"/>
