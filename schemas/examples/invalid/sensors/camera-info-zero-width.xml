<!-- expect: invalid: '0' is not a valid value of the atomic type -->
<sensors:CameraInfo xmlns:sensors="urn:hri:sensors:1" stamp="1797000100.52" seq="3011" source="sensors" frame="camera" width="0" height="240" fx="286.5" fy="286.5" cx="159.5" cy="119.5"/>
