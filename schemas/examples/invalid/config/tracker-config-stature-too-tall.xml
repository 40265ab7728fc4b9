<!-- expect: invalid: maxInclusive -->
<config:TrackerConfig xmlns:config="urn:hri:config:1" stamp="1797000102" seq="5" source="supervisor" target="fusion" stature="3.1"/>
