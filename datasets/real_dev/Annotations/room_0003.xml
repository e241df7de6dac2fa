<annotation>
  <folder>JPEGImages</folder>
  <filename>room_0003.jpg</filename>
  <source>real photograph, camera photo</source>
  <size>
    <width>416</width>
    <height>640</height>
    <depth>3</depth>
  </size>
  <segmented>1</segmented>
</annotation>
