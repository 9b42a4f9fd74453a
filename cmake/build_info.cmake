# Writes OUT (a C++ file defining twin::app::build_commit()) with the source tree's
# commit as `git describe --always --dirty` gives it, or "unknown" outside a git
# checkout. Run on every build; configure_file rewrites OUT only when the commit
# changed, so nothing recompiles otherwise.
execute_process(COMMAND git -C "${SOURCE_DIR}" describe --always --dirty --abbrev=12
                OUTPUT_VARIABLE TWIN_COMMIT OUTPUT_STRIP_TRAILING_WHITESPACE ERROR_QUIET RESULT_VARIABLE failed)
if(failed OR TWIN_COMMIT STREQUAL "")
  set(TWIN_COMMIT "unknown")
endif()
file(WRITE "${OUT}.in" "namespace twin::app {\nconst char* build_commit() { return \"@TWIN_COMMIT@\"; }\n}  // namespace twin::app\n")
configure_file("${OUT}.in" "${OUT}" @ONLY)
