<!-- expect: invalid: enumeration -->
<scene:SceneEvent xmlns:scene="urn:hri:scene:1" stamp="1797000104.5" seq="31" source="scene_model" kind="delete" object_id="mug-1"/>
