# scene: static geometry (ground, cylinders, boxes, meshes), the forest generator, the scene
# registry and the ray-cast depth camera. DESIGN §7.
arcnav_add_library(scene
  SOURCES scene.cc forest.cc scene_registry.cc depth_camera.cc depth_png.cc
  DEPS arcnav::common arcnav::perception embree assimp::assimp)
target_sources(arcnav_scene PRIVATE disaster_mesh.cc disaster_reachability.cc disaster_scenes.cc
  scene_gltf.cc)
# The camera's per-pixel loops vectorise only when sqrt need not set errno (its arguments are
# never negative) and the selects may evaluate both sides (nothing reads FP exception flags).
# Neither flag changes a computed value.
set_source_files_properties(depth_camera.cc PROPERTIES COMPILE_OPTIONS
                            "-fno-math-errno;-fno-trapping-math")

arcnav_add_test(scene_test
  SOURCES test/scene_test.cc test/forest_test.cc test/depth_camera_test.cc test/capsule_test.cc
  DEPS arcnav::scene)
arcnav_add_test(disaster_test SOURCES test/disaster_test.cc DEPS arcnav::scene)
arcnav_add_test(scene_gltf_test SOURCES test/scene_gltf_test.cc DEPS arcnav::scene)
add_executable(disaster_pictures disaster_pictures.cc)
target_link_libraries(disaster_pictures PRIVATE arcnav::scene)
target_compile_options(disaster_pictures PRIVATE ${ARCNAV_WARNINGS})
