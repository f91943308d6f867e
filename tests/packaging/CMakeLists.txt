# packaging/get-test-data.sh: its checksum list against the real test data, and its fetch, refusal and repair
# through a file:// copy of the origins (get_test_data_test.sh). Skipped (exit 77) without the data, failed under CI.
add_test(NAME packaging.get_test_data_checks_fetches_and_refuses
         COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/get_test_data_test.sh ${TILAM_TEST_DATA_DIR})
set_tests_properties(packaging.get_test_data_checks_fetches_and_refuses PROPERTIES
                     SKIP_RETURN_CODE 77 TIMEOUT 300 LABELS packaging)
