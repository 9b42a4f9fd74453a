add_library(twin_models
  src/robot.cpp
  src/payload.cpp
  src/kinematics.cpp
  src/mjcf.cpp
  src/mujoco_support.cpp
  src/dynamics.cpp)
target_include_directories(twin_models PUBLIC include)
target_link_libraries(twin_models PUBLIC mujoco::mujoco Eigen3::Eigen
  PRIVATE urdfdom::urdfdom_model assimp::assimp)
target_compile_definitions(twin_models PRIVATE TWIN_MODELS_DIR="${CMAKE_CURRENT_SOURCE_DIR}")

# Writes the visual meshes: make_meshes <models>/assets
add_executable(make_meshes tools/make_meshes.cpp)
# Writes the shipped MJCF: export_mjcf <models>/kr210_r2700_extra.xml
add_executable(export_mjcf tools/export_mjcf.cpp)
target_link_libraries(export_mjcf PRIVATE twin_models)

twin_add_test(models_test tests/models_test.cpp)
target_link_libraries(models_test PRIVATE twin_models assimp::assimp urdfdom::urdfdom_model)
target_compile_definitions(models_test PRIVATE TWIN_MODELS_DIR="${CMAKE_CURRENT_SOURCE_DIR}")
# The test regenerates the meshes into a temp folder and compares them with assets/.
add_dependencies(models_test make_meshes)
target_compile_definitions(models_test PRIVATE TWIN_MAKE_MESHES="$<TARGET_FILE:make_meshes>")
