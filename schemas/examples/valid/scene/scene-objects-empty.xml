<scene:SceneObjects xmlns:scene="urn:hri:scene:1" stamp="1797000105.01" seq="40" source="scene_model" corr="q-13"/>
