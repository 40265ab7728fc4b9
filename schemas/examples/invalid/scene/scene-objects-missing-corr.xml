<!-- expect: invalid: The attribute 'corr' is required but missing -->
<scene:SceneObjects xmlns:scene="urn:hri:scene:1" stamp="1797000105.01" seq="40" source="scene_model"/>
