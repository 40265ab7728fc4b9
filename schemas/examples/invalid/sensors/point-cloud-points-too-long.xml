<!-- expect: invalid: array text has 68 base64 characters -->
<sensors:PointCloud xmlns:sensors="urn:hri:sensors:1" stamp="1797000100.5" seq="1204" source="sensors" frame="tof" width="160" height="124" min_range="0.5" max_range="7.5"><points dtype="float32" shape="4 3" encoding="base64">AAAAQmxUvVr1BD1J1Pk/wYsuPizNSb+1uP4/o4F7PTqLXb/1F/c/bCJDPgfTBz+97gBA</points></sensors:PointCloud>
