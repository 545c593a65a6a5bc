# Browser tests (label "browser"): report.html and review.html in headless Chromium through
# puppeteer-core. They report SKIPPED (exit 77), never passed, when Chromium, Node.js or
# puppeteer-core is missing; `scripts/deps --browser` installs all three.
if(TARGET trajcast AND TARGET firmware_sim)
  foreach(what review report)
    add_test(NAME "browser.${what}_page"
             COMMAND ${CMAKE_CURRENT_SOURCE_DIR}/run_browser_test.sh ${what} $<TARGET_FILE:trajcast>
                     $<TARGET_FILE:firmware_sim> ${CMAKE_CURRENT_BINARY_DIR}/${what})
    set_tests_properties("browser.${what}_page" PROPERTIES LABELS browser SKIP_RETURN_CODE 77 TIMEOUT 600)
  endforeach()
endif()
