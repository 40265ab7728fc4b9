<!-- expect: invalid: corr -->
<config:ConfigAck xmlns:config="urn:hri:config:1" stamp="1797000102.2" seq="3" source="fusion" applied="true"/>
