<!-- expect: invalid: The attribute 'target' is required but missing -->
<config:TrackerConfig xmlns:config="urn:hri:config:1" stamp="1797000102" seq="5" source="supervisor" max_iterations="15"/>
