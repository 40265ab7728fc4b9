<!-- expect: invalid: This element is not expected -->
<scene:SceneQuery xmlns:scene="urn:hri:scene:1" stamp="1797000105" seq="12" source="oas" id="q-12"><xpath>/*[@type='cup']</xpath><match type="cup"/></scene:SceneQuery>
