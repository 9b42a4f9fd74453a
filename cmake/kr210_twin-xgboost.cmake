# XGBoost ships no CMake package in Debian: its header and library are found
# directly and wrapped in the target xgboost::xgboost, for the build and for the
# installed package alike. Sets kr210_twin_xgboost_FOUND.
set(kr210_twin_xgboost_FOUND TRUE)
if(NOT TARGET xgboost::xgboost)
  find_path(XGBOOST_INCLUDE_DIR xgboost/c_api.h)
  find_library(XGBOOST_LIBRARY xgboost)
  if(XGBOOST_INCLUDE_DIR AND XGBOOST_LIBRARY)
    add_library(xgboost::xgboost UNKNOWN IMPORTED)
    set_target_properties(xgboost::xgboost PROPERTIES IMPORTED_LOCATION "${XGBOOST_LIBRARY}"
      INTERFACE_INCLUDE_DIRECTORIES "${XGBOOST_INCLUDE_DIR}")
  else()
    set(kr210_twin_xgboost_FOUND FALSE)
  endif()
endif()
