# RHEO_SANITIZE: AddressSanitizer + UndefinedBehaviorSanitizer for everything this project
# compiles and links (the system libraries stay uninstrumented). Any UB report is fatal, so a
# test fails instead of printing a warning nobody reads. scripts/test-sanitized.sh builds such
# a tree beside the normal one and runs the unit and fake-worker tests in it (CI does).
if(RHEO_SANITIZE)
  set(rheo_sanitizers -fsanitize=address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_compile_options(${rheo_sanitizers})
  # GCC 12 with -fsanitize=address warns about std::regex internals (maybe-uninitialized in
  # <bits/std_function.h>): false positives in system headers, not worth a log full of them.
  add_compile_options($<$<CXX_COMPILER_ID:GNU>:-Wno-maybe-uninitialized>)
  add_link_options(${rheo_sanitizers})
endif()
