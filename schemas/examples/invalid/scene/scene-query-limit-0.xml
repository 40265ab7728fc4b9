<!-- expect: invalid: minInclusive -->
<scene:SceneQuery xmlns:scene="urn:hri:scene:1" stamp="1797000105" seq="12" source="oas" id="q-12" limit="0"><match type="cup"/></scene:SceneQuery>
