file(READ "${IN}" content HEX)
string(REGEX REPLACE "([0-9a-f][0-9a-f])" "'\\\\x\\1'," bytes "${content}")
file(WRITE "${OUT}" "namespace rheo::embedded {\nstatic const char ${SYMBOL}_data[] = {${bytes} 0};\nextern const char* const ${SYMBOL};\nconst char* const ${SYMBOL} = ${SYMBOL}_data;\n}\n")
