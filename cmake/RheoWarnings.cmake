# rheo_warnings: INTERFACE target carrying the warning flags for our own code only.
add_library(rheo_warnings INTERFACE)
target_compile_options(rheo_warnings INTERFACE
  -Wall -Wextra -Wpedantic -Wshadow -Wconversion -Wno-sign-conversion
  -Wnon-virtual-dtor -Wold-style-cast -Woverloaded-virtual
  $<$<BOOL:${RHEO_WERROR}>:-Werror>)
