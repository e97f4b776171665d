# Compiles every .java file under SRC_DIR into OUT_DIR (the file list is only known after lcm-gen).
file(GLOB_RECURSE sources ${SRC_DIR}/*.java)
if(NOT sources)
  message(FATAL_ERROR "lcm-gen produced no Java sources in ${SRC_DIR}")
endif()
execute_process(
  COMMAND ${JAVAC} -nowarn -encoding UTF-8 --release 11 -cp ${CLASSPATH} -d ${OUT_DIR} ${sources}
  RESULT_VARIABLE rc)
if(NOT rc EQUAL 0)
  message(FATAL_ERROR "javac failed (${rc})")
endif()
