<!-- expect: invalid: The attribute 'object_id' is required but missing -->
<scene:SceneEvent xmlns:scene="urn:hri:scene:1" stamp="1797000104.5" seq="31" source="scene_model" kind="remove"/>
