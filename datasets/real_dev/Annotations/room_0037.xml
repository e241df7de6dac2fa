<annotation>
  <folder>JPEGImages</folder>
  <filename>room_0037.jpg</filename>
  <source>real photograph, camera photo</source>
  <size>
    <width>480</width>
    <height>640</height>
    <depth>3</depth>
  </size>
  <segmented>1</segmented>
</annotation>
