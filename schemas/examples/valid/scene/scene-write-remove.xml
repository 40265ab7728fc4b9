<scene:SceneWrite xmlns:scene="urn:hri:scene:1" stamp="1797000100.5" seq="13" source="dialog" id="w-8" op="remove" object_id="cup-1"/>
