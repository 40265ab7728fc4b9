<!-- expect: invalid: enumeration -->
<system:SystemState xmlns:system="urn:hri:system:1" stamp="1" seq="1" source="supervisor" robot="biron" host="h" phase="running"><service name="a" state="sleeping" restarts="0" since="1"/></system:SystemState>
