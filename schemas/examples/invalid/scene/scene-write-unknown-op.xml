<!-- expect: invalid: enumeration -->
<scene:SceneWrite xmlns:scene="urn:hri:scene:1" stamp="1797000100.5" seq="12" source="oas" id="w-7" op="upsert" object_id="cup-1"/>
