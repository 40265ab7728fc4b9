<!-- expect: invalid: minLength -->
<scene:SceneQuery xmlns:scene="urn:hri:scene:1" stamp="1797000105" seq="12" source="oas" id="q-12"><xpath></xpath></scene:SceneQuery>
