<sensors:CameraInfo xmlns:sensors="urn:hri:sensors:1" stamp="1797000100.52" seq="3012" source="sensors" frame="camera" width="320" height="240" fx="343.1" fy="343.1" cx="159.5" cy="119.5" pan="0" tilt="0">
  <pose><position x="0.05" y="0" z="1.4"/><orientation w="0.5" x="-0.5" y="0.5" z="-0.5"/></pose>
</sensors:CameraInfo>
