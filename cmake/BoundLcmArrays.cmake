# Run as `cmake -D HEADERS="a.hpp;b.hpp" -P BoundLcmArrays.cmake` after lcm-gen.
#
# lcm-gen's C++ decoders size each variable array from its count field before reading a single
# element, so one garbage message can ask for 2^31 elements (gigabytes) before the length check
# fails. Every element takes at least one byte on the wire, so a count larger than the bytes
# left (or negative) cannot be valid: this inserts that check before each such resize, and the
# decoder returns -1 (a refused message) instead of allocating. A string length below 1 (it
# counts the NUL) is refused the same way instead of throwing from std::string::assign.
foreach(header ${HEADERS})
  file(READ ${header} text)
  string(REGEX REPLACE
         "([ \t]*)this->([A-Za-z0-9_]+)\\.resize\\(this->([A-Za-z0-9_]+)\\);"
         "\\1if (this->\\3 < 0 || this->\\3 > maxlen - pos) return -1;  // aurora: bounded\n\\1this->\\2.resize(this->\\3);"
         text "${text}")
  # Strings: lcm-gen checks a string's length against the bytes left but not that it is at
  # least 1 (the terminating NUL): 0 or a negative length makes assign() throw length_error.
  string(REGEX REPLACE
         "if\\((__[A-Za-z0-9_]+_len__|__elem_len) > maxlen - pos\\) return -1;"
         "if(\\1 < 1 || \\1 > maxlen - pos) return -1;  // aurora: bounded"
         text "${text}")
  file(WRITE ${header} "${text}")
endforeach()
