<annotation>
  <folder>JPEGImages</folder>
  <filename>room_0019.jpg</filename>
  <source>real photograph, camera photo</source>
  <size>
    <width>448</width>
    <height>336</height>
    <depth>3</depth>
  </size>
  <segmented>1</segmented>
</annotation>
