/* routes.c - the route table of the API: every endpoint of the server, one
 * row each (http.h explains the columns and the pattern syntax). The
 * OpenAPI document (server/openapi.json) describes exactly these rows: the
 * route test (tests/http/test_routes) compares the two. */
#include "api.h"

static const svc_bucket maps = SVC_BUCKET_MAPS, recipes = SVC_BUCKET_RECIPES;
static const int manifest = SVC_PART_MANIFEST, height_f32 = UG_BLOB_HEIGHT_F32,
                 variant_f32 = UG_BLOB_VARIANT_F32, leaf_f32 = UG_BLOB_LEAF_LAYER_F32,
                 height_png = UG_BLOB_HEIGHT_PNG;
static const int root = API_STATIC_ROOT, web = API_STATIC_WEB, vendor = API_STATIC_VENDOR;

static const char *const scene_query[] = {"map", "recipe", NULL};
static const char *const render_query[] = {"map", "recipe", "width", "height", "t",
                                           "eye", "target", "fov", "ao", "assets", NULL};
static const char *const glb_query[] = {"map", "recipe", "texture", "instancing", "assets", NULL};
static const char *const world_render_query[] = {"map", "recipe", "width", "height", "eye",
                                                 "target", "fov", "view", "lod", NULL};

const http_route api_routes[] = {
    {HTTP_GET, "/healthz", api_healthz, "healthz", NULL, 0, 0, NULL, "liveness"},
    {HTTP_GET, "/readyz", api_readyz, "readyz", NULL, 0, 0, NULL, "readiness of store, renderer, assets"},
    {HTTP_GET, "/metrics", api_metrics, "metrics", NULL, 0, 0, NULL, "Prometheus metrics"},
    {HTTP_GET, "/openapi.json", api_openapi, "openapi", NULL, 0, 0, NULL, "this API as OpenAPI 3.1"},
    {HTTP_GET, "/v1/maps", api_upload_list, "maps", NULL, 0, 0, &maps, "list maps"},
    {HTTP_POST, "/v1/maps", api_map_post, "maps", NULL, UG_MAP_MAX_BYTES, 1, NULL, "upload a scene map"},
    {HTTP_GET, "/v1/maps/{id}", api_upload_get, "map", NULL, 0, 0, &maps, "a map's PNG"},
    {HTTP_GET, "/v1/recipes", api_upload_list, "recipes", NULL, 0, 0, &recipes, "list recipes"},
    {HTTP_POST, "/v1/recipes", api_recipe_post, "recipes", NULL, UG_RECIPE_MAX_BYTES, 1, NULL,
     "upload a recipe"},
    {HTTP_GET, "/v1/recipes/{id}", api_upload_get, "recipe", NULL, 0, 0, &recipes, "a recipe's JSON"},
    {HTTP_GET, "/v1/assets/files", api_asset_file_list, "asset_files", NULL, 0, 0, NULL,
     "list asset files"},
    {HTTP_POST, "/v1/assets/files", api_asset_file_post, "asset_files", NULL, SVC_ASSET_FILE_MAX_BYTES, 1,
     NULL, "upload a texture (PNG, JPEG) or a model (OBJ)"},
    {HTTP_GET, "/v1/assets/files/{id}", api_asset_file_get, "asset_file", NULL, 0, 0, NULL,
     "an asset file's bytes"},
    {HTTP_GET, "/v1/assets/packs", api_pack_list, "packs", NULL, 0, 0, NULL, "list asset packs"},
    {HTTP_POST, "/v1/assets/packs", api_pack_post, "packs", NULL, SVC_PACK_MAX_BYTES, 1, NULL,
     "upload an asset pack"},
    {HTTP_GET, "/v1/assets/packs/{id}", api_pack_get, "pack", NULL, 0, 0, NULL, "an asset pack's canonical JSON"},
    {HTTP_GET, "/v1/assets/packs/{id}/models/{slot}.obj", api_pack_model, "pack", NULL, 0, 0, NULL,
     "a pack's model as the renderer draws it"},
    {HTTP_GET, "/v1/scenes/{seed}", api_scene_part, "scene", scene_query, 0, 0, &manifest,
     "a scene's manifest"},
    {HTTP_GET, "/v1/scenes/{seed}/height.f32", api_scene_part, "blob", scene_query, 0, 0, &height_f32,
     "height grid"},
    {HTTP_GET, "/v1/scenes/{seed}/variant.f32", api_scene_part, "blob", scene_query, 0, 0, &variant_f32,
     "variant grid"},
    {HTTP_GET, "/v1/scenes/{seed}/leaf_layer.f32", api_scene_part, "blob", scene_query, 0, 0, &leaf_f32,
     "leaf-layer grid"},
    {HTTP_GET, "/v1/scenes/{seed}/height.png", api_scene_part, "blob", scene_query, 0, 0, &height_png,
     "16-bit height PNG"},
    {HTTP_GET, "/v1/scenes/{seed}/instances/{kind}.bin", api_scene_instances, "blob", scene_query, 0, 0,
     NULL, "instance matrices of one foliage kind"},
    {HTTP_GET, "/v1/scenes/{seed}/render.png", api_render, "render", render_query, 0, 0, NULL,
     "a picture rendered by the server"},
    {HTTP_GET, "/v1/scenes/{seed}/scene.glb", api_scene_glb, "glb", glb_query, 0, 0, NULL,
     "the scene as one binary glTF file"},
    {HTTP_GET, "/v1/worlds/{seed}/tiles/{level}/{tx}/{ty}", api_tile_part, "tile", scene_query, 0, 0,
     &manifest, "a world tile's manifest"},
    {HTTP_GET, "/v1/worlds/{seed}/tiles/{level}/{tx}/{ty}/height.f32", api_tile_part, "tile_blob",
     scene_query, 0, 0, &height_f32, "tile height grid"},
    {HTTP_GET, "/v1/worlds/{seed}/tiles/{level}/{tx}/{ty}/variant.f32", api_tile_part, "tile_blob",
     scene_query, 0, 0, &variant_f32, "tile variant grid"},
    {HTTP_GET, "/v1/worlds/{seed}/tiles/{level}/{tx}/{ty}/leaf_layer.f32", api_tile_part, "tile_blob",
     scene_query, 0, 0, &leaf_f32, "tile leaf-layer grid"},
    {HTTP_GET, "/v1/worlds/{seed}/tiles/{level}/{tx}/{ty}/height.png", api_tile_part, "tile_blob",
     scene_query, 0, 0, &height_png, "tile 16-bit height PNG"},
    {HTTP_GET, "/v1/worlds/{seed}/tiles/{level}/{tx}/{ty}/instances/{kind}.bin", api_tile_instances,
     "tile_blob", scene_query, 0, 0, NULL, "tile instance matrices of one foliage kind"},
    {HTTP_GET, "/v1/worlds/{seed}/render.png", api_world_render, "world_render", world_render_query, 0, 0,
     NULL, "a picture of the world rendered by the server"},
    {HTTP_GET, "/", api_static_file, "root", http_any_query, 0, 0, &root,
     "the web page (its query is the page's own permalink)"},
    {HTTP_GET, "/web/{path+}", api_static_file, "web", NULL, 0, 0, &web, "the web page's files"},
    {HTTP_GET, "/vendor/{package}/{path+}", api_static_file, "vendor", NULL, 0, 0, &vendor,
     "npm packages the page imports"},
    {HTTP_GET, "/assets/index.json", api_asset, "assets", NULL, 0, 0, NULL, "the renderer's asset list"},
    {HTTP_GET, "/assets/{path+}", api_asset, "assets", NULL, 0, 0, NULL, "one renderer asset"},
};

const size_t api_nroutes = sizeof api_routes / sizeof api_routes[0];
