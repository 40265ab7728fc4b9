<!-- expect: invalid: minInclusive -->
<config:TrackerConfig xmlns:config="urn:hri:config:1" stamp="1797000102" seq="5" source="supervisor" target="fusion" max_iterations="0"/>
