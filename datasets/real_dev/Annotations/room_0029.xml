<annotation>
  <folder>JPEGImages</folder>
  <filename>room_0029.jpg</filename>
  <source>real photograph, camera photo</source>
  <size>
    <width>640</width>
    <height>419</height>
    <depth>3</depth>
  </size>
  <segmented>1</segmented>
</annotation>
