# tests/docs: the numbers README.md, scenes/README.md and renders/README.md print are the
# program's (issue 17). readme_numbers.py runs the commands the docs show and checks each
# number against the docs with a tolerance per kind of number (timings excluded); with
# --write it writes the program's values into the docs, the one command that regenerates
# them:
#   /usr/bin/python3 tests/docs/readme_numbers.py --undulab build/undulab --groups fast,slow --write
#   docs.readme       the fast claims (the corn snake, the base cases, the rtol study, the
#                     gallery's numbers: about 5 s), label docs, in the default suite
#   docs.readme_slow  the C. elegans rows, the window and eps studies, the Bullet twin agreement table (about 10 min),
#                     labels docs and slow
# Debian's /usr/bin/python3 on purpose (the python3 first on PATH may be another one).
set(UL_DOCS_PY /usr/bin/python3)
if(NOT EXISTS ${UL_DOCS_PY})
  set(UL_DOCS_PY ${Python3_EXECUTABLE})
endif()
if(UL_DOCS_PY)
  add_test(NAME docs.readme
           COMMAND ${UL_DOCS_PY} ${CMAKE_CURRENT_SOURCE_DIR}/readme_numbers.py --undulab $<TARGET_FILE:undulab>)
  set_tests_properties(docs.readme PROPERTIES LABELS "docs" TIMEOUT 120)
  add_test(NAME docs.readme_slow
           COMMAND ${UL_DOCS_PY} ${CMAKE_CURRENT_SOURCE_DIR}/readme_numbers.py --undulab $<TARGET_FILE:undulab>
                   --groups slow)
  set_tests_properties(docs.readme_slow PROPERTIES LABELS "docs;slow" TIMEOUT 2400)
endif()
