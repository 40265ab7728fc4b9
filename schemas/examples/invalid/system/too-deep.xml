<!-- expect: hostile: nested deeper than 16 -->
<system:SystemState xmlns:system="urn:hri:system:1" stamp="1" seq="1" source="supervisor" robot="biron" host="h" phase="running"><a><a><a><a><a><a><a><a><a><a><a><a><a><a><a><a></a></a></a></a></a></a></a></a></a></a></a></a></a></a></a></a></system:SystemState>
