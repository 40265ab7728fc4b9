<system:SystemState xmlns:system="urn:hri:system:1" stamp="0" seq="1" source="supervisor" robot="biron" host="h" phase="starting"/>
