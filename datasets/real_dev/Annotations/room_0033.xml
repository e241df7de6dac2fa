<annotation>
  <folder>JPEGImages</folder>
  <filename>room_0033.jpg</filename>
  <source>real photograph, camera photo</source>
  <size>
    <width>375</width>
    <height>500</height>
    <depth>3</depth>
  </size>
  <segmented>1</segmented>
</annotation>
