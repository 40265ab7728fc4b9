<!-- expect: invalid: minExclusive -->
<sensors:CameraInfo xmlns:sensors="urn:hri:sensors:1" stamp="1797000100.52" seq="3011" source="sensors" frame="camera" width="320" height="240" fx="0" fy="286.5" cx="159.5" cy="119.5"/>
