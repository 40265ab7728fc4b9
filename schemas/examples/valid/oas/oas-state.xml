<oas:OasState xmlns:oas="urn:hri:oas:1" stamp="1797000101.1" seq="44" source="oas" state="ObjDet" request="req-17" trigger="object_type_known"/>
