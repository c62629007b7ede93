# forest_rings_smoke: canopy_forest_rings tiny (36 trees, 200 leaves, 160x90) under validation; checks the
# FORM of its lines, that the lone tree's V is close to the exact cast (MAE below 0.1: the yardstick itself works;
# 0.03 measured), and that bad options are refused by name.
include(${CMAKE_CURRENT_LIST_DIR}/smoke_run.cmake)
canopy_smoke_refused("--size" ${TOOL} --size 4x4)
canopy_smoke_refused("--lod" ${TOOL} --lod sometimes)
canopy_smoke_refused("--trees" ${TOOL} --trees 0)
canopy_smoke_refused("--light" ${TOOL} --light 0,1,0)
canopy_smoke_refused("--self-maps" ${TOOL} --self-maps sometimes)
canopy_smoke_refused("--self-buckets" ${TOOL} --self-buckets 0)
canopy_smoke_refused("--self-blend" ${TOOL} --self-blend sometimes)
canopy_smoke_refused("--impostor-buckets" ${TOOL} --impostor-buckets 0)
canopy_smoke_run(${TOOL} --trees 36 --leaves 200 --size 160x90 --map 256 --stride 1 --outside 5 --height 10)
set(ring "pixels=[0-9]+ mae=${num} mean_v=${num} mean_exact=${num}\n")
canopy_smoke_expect(canopy_forest_rings
    "forest_rings_scene trees=36 leaves=200 radius=${num} size=160x90 map=256 stride=1 .* self_maps=on self_buckets=128 self_size=512 impostors=0 self_blend=off impostor_buckets=8\n"
    "forest_ring lod=off from=0 to=20 ${ring}"
    "forest_ring lod=off from=120 to=inf ${ring}"
    "forest_ring_tree lod=off pixels=[1-9][0-9]* mae=0\\.0[0-9]+ mean_v=${num} mean_exact=${num}\n"
    "forest_ring_goal lod=off worst_mae_ratio=${num} worst_mean_gap=${num} non_finite=0\n"
    "forest_ring lod=on from=60 to=120 ${ring}"
    "forest_ring_goal lod=on worst_mae_ratio=${num} worst_mean_gap=${num} non_finite=0\n")
