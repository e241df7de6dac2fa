<annotation>
  <folder>JPEGImages</folder>
  <filename>room_0027.jpg</filename>
  <source>real photograph, camera photo</source>
  <size>
    <width>320</width>
    <height>240</height>
    <depth>3</depth>
  </size>
  <segmented>1</segmented>
</annotation>
