<scene:SceneObject xmlns:scene="urn:hri:scene:1" stamp="1797000104.5" seq="31" source="scene_model" id="cup-2" type="cup" owner="Anna" name="favourite cup" created="1797000104.3" updated="1797000104.3">
  <symbolic colour="blue" relation="on the table" shape="cylinder"/>
  <visual frame="base">
    <hsi h="212" s="0.78" i="0.41"/>
    <position x="1.64" y="0.48" z="0.76"/>
    <view dtype="uint8" shape="12 16 3" encoding="base64">yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60qjwUqjwUqjwUqjwUqjwUqjwUqjwUqjwUqjwUqjwUyL60yL60yL60yL60yL60yL60qjwUqjwUqjwUqjwUqjwUqjwUqjwUqjwUqjwUqjwUyL60yL60yL60yL60yL60yL60qjwUqjwUqjwUqjwUqjwUqjwUqjwUqjwUqjwUqjwUljIPljIPyL60yL60yL60yL60qjwUqjwUqjwUqjwUqjwUqjwUqjwUqjwUqjwUqjwUljIPljIPyL60yL60yL60yL60qjwUqjwUqjwUqjwUqjwUqjwUqjwUqjwUqjwUqjwUljIPljIPyL60yL60yL60yL60qjwUqjwUqjwUqjwUqjwUqjwUqjwUqjwUqjwUqjwUljIPljIPyL60yL60yL60yL60qjwUqjwUqjwUqjwUqjwUqjwUqjwUqjwUqjwUqjwUyL60yL60yL60yL60yL60yL60qjwUqjwUqjwUqjwUqjwUqjwUqjwUqjwUqjwUqjwUyL60yL60yL60yL60yL60yL60qjwUqjwUqjwUqjwUqjwUqjwUqjwUqjwUqjwUqjwUyL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60yL60</view>
  </visual>
</scene:SceneObject>
