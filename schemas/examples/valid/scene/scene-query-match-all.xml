<scene:SceneQuery xmlns:scene="urn:hri:scene:1" stamp="1797000105" seq="12" source="oas" id="q-14"><match/></scene:SceneQuery>
