<config:TrackerConfig xmlns:config="urn:hri:config:1" stamp="1797000103" seq="6" source="dialog" target="fusion" id="cfg-7" stature="1.62"/>
