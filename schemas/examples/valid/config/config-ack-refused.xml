<config:ConfigAck xmlns:config="urn:hri:config:1" stamp="1797000102.2" seq="4" source="fusion" corr="cfg-6" applied="false">
  <reason>TrackerConfig for 'activity': this is fusion</reason>
</config:ConfigAck>
