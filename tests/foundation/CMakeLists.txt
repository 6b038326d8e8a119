mpcal_add_gtest(test_foundation SOURCES test_constants.cpp test_quote.cpp LIBS mpcal_common_headers LABELS foundation)
mpcal_add_program_test(source_format COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_format.sh ${PROJECT_SOURCE_DIR}
                       LABELS foundation)
mpcal_add_program_test(shell_pipefail_grep
                       COMMAND sh ${CMAKE_CURRENT_SOURCE_DIR}/check_pipefail.sh ${PROJECT_SOURCE_DIR}
                       LABELS foundation)
