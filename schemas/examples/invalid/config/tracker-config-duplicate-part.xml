<!-- expect: invalid: part name 'head' occurs twice -->
<config:TrackerConfig xmlns:config="urn:hri:config:1" stamp="1797000102" seq="5" source="supervisor" target="fusion"><part name="head" granularity="fine"/><part name="head" granularity="coarse"/></config:TrackerConfig>
