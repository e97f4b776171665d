# One place for compiler warnings: every target of the project calls aurora_warnings().
function(aurora_warnings target)
  target_compile_options(${target} PRIVATE
    -Wall -Wextra -Wpedantic -Wshadow -Wnon-virtual-dtor -Woverloaded-virtual
    -Wcast-align -Wnull-dereference -Wformat=2 -Wimplicit-fallthrough)
  if(AURORA_WERROR)
    target_compile_options(${target} PRIVATE -Werror)
  endif()
endfunction()
