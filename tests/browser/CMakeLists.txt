# The live page in headless Chromium (tests/browser/live_page_test.py, issue 18): fake camera +
# polard with [http] on, the page driven over the DevTools protocol. Label integration (it
# starts processes: run in a private network namespace, README "Tests"); it skips (exit 77)
# where chromium or python3-websocket is absent. browser.live_page_token: polard requires a
# token and the page gets it as ?token=, so every request the page makes must carry it.
foreach(variant live_page live_page_token)
  set(extra)
  if(variant STREQUAL "live_page_token")
    set(extra --token)
  endif()
  add_test(NAME browser.${variant}
           COMMAND /usr/bin/python3 ${CMAKE_CURRENT_SOURCE_DIR}/live_page_test.py --build-dir ${PROJECT_BINARY_DIR} ${extra})
  set_tests_properties(browser.${variant} PROPERTIES LABELS integration SKIP_RETURN_CODE 77 TIMEOUT 240
                       RESOURCE_LOCK gvcp_loopback)
endforeach()
