openapi: 3.0.3
info:
  title: travsim labelling service
  version: 0.1.0
  description: |
    `travsim serve --listen 127.0.0.1:8080 --data DIR [--workers N] [--token-file F]`.
    Jobs (campaigns, maps, plans) run on N workers in submission order and persist in DIR/service.sqlite;
    a restarted server resumes interrupted jobs (campaigns from their trial store). Every error is a JSON
    object `{"error": "..."}` whose message names the field at fault. With `--token-file`, every
    endpoint except /v1/health needs `Authorization: Bearer TOKEN` (else 401). Coordinates are metres in
    the terrain's local frame (origin at the south-west corner, x east, y north).
servers:
  - url: http://127.0.0.1:8080
components:
  securitySchemes:
    bearer: {type: http, scheme: bearer}
  schemas:
    Error:
      type: object
      properties: {error: {type: string}}
    Terrain:
      type: object
      properties:
        id: {type: string, description: FNV-1a hash of the grid and heights (same heights, same id)}
        rows: {type: integer}
        cols: {type: integer}
        resolution_m: {type: number}
        source: {type: string, description: '"upload" or the generator parameters'}
    Generator:
      type: object
      required: [kind]
      additionalProperties: false
      properties:
        kind: {type: string, description: 'travsim terrain kinds (flat, ramp, step, stairs, ditch, bars, bumps, holes, rough, rocks, mixed, course)'}
        size_m: {type: array, items: {type: number}, minItems: 2, maxItems: 2, default: [20, 20]}
        resolution_m: {type: number, default: 0.05}
        seed: {type: integer, default: 0}
    JobRequest:
      type: object
      required: [kind]
      additionalProperties: false
      properties:
        kind: {type: string, enum: [campaign, map, plan, settle]}
        robot: {type: string, description: 'built-in robot (GET /v1/robots); campaign: required; map/plan: taken from the referenced job'}
        terrain: {type: string, description: 'terrain id; campaign and map: required; plan: the map job''s'}
        parameters:
          type: object
          description: |
            campaign: trials (1..200000, default 200), seed (default 0), tile_m (default 0.65), threads (default 1).
            map: campaign_job (required; the map job waits for it), model (mlp | tree | forest, default mlp),
            repeats (random splits for the metrics, default 10), hidden (10), max_depth (8), seed (0),
            tile_m (default: the campaign's).
            plan: map_job (required; waits for it), start and goal ([x, y] m, required), planner
            (dijkstra | astar | rrtstar | prmstar | informedrrtstar | bitstar, default astar), lambda (10.0 m per nat: cost = distance + lambda x -ln p),
            min_probability (0.5), time_s (sampling planners, 1.0), seed (1).
            settle (robot and terrain required): stride_m (default: the terrain's resolution), headings
            (1 | 4 | 8, default 1), method (physics | quasi-static, default physics), threads (1),
            max_time_s (physics settle limit, 2.0).
            Unknown parameters are refused. The job's stored parameters include every default.
    Job:
      type: object
      properties:
        id: {type: string, example: job-000001}
        kind: {type: string}
        robot: {type: string}
        terrain: {type: string}
        parameters: {type: object}
        state: {type: string, enum: [queued, running, done, failed, cancelled]}
        progress: {type: number, description: 0..1}
        done: {type: integer, description: 'work units finished (trials for a campaign)'}
        total: {type: integer}
        eta_s: {type: number, nullable: true}
        error: {type: string, nullable: true}
        depends_on: {type: string}
        created: {type: number, description: Unix time, s}
        started: {type: number, nullable: true}
        finished: {type: number, nullable: true}
security:
  - bearer: []
paths:
  /v1/health:
    get:
      security: []
      summary: Liveness and queue length (never needs a token)
      responses:
        '200': {description: ok, content: {application/json: {schema: {type: object, properties: {status: {type: string}, workers: {type: integer}, queued: {type: integer}, running: {type: integer}}}}}}
  /v1/robots:
    get:
      summary: Built-in robots
      responses:
        '200': {description: robots, content: {application/json: {schema: {type: object, properties: {robots: {type: array, items: {type: object}}}}}}}
        '401': {description: missing or wrong token, content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
  /v1/terrains:
    post:
      summary: Upload a GeoTIFF (any body that is not JSON) or generate one from a spec (application/json)
      requestBody:
        content:
          image/tiff: {schema: {type: string, format: binary}}
          application/json: {schema: {$ref: '#/components/schemas/Generator'}}
      responses:
        '201': {description: stored, content: {application/json: {schema: {$ref: '#/components/schemas/Terrain'}}}}
        '200': {description: already stored (same heights), content: {application/json: {schema: {$ref: '#/components/schemas/Terrain'}}}}
        '400': {description: not a raster, NaN-only, too many cells, bad generator field, content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
        '413': {description: body over --max-upload-mb, content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
  /v1/terrains/{id}:
    get:
      parameters: [{name: id, in: path, required: true, schema: {type: string}}]
      responses:
        '200': {description: the terrain, content: {application/json: {schema: {$ref: '#/components/schemas/Terrain'}}}}
        '404': {description: unknown, content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
  /v1/jobs:
    post:
      summary: Submit a job (validated up front)
      requestBody:
        required: true
        content: {application/json: {schema: {$ref: '#/components/schemas/JobRequest'}}}
      responses:
        '201': {description: queued; Location header names the job, content: {application/json: {schema: {$ref: '#/components/schemas/Job'}}}}
        '400': {description: 'malformed JSON, unknown kind/robot/terrain/job, bad or unknown parameter (the message names the field)', content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
        '503': {description: queue full (--max-queued), content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
    get:
      summary: Every job, in submission order
      responses:
        '200': {description: jobs, content: {application/json: {schema: {type: object, properties: {jobs: {type: array, items: {$ref: '#/components/schemas/Job'}}}}}}}
  /v1/jobs/{id}:
    parameters: [{name: id, in: path, required: true, schema: {type: string}}]
    get:
      summary: State, progress, ETA, error
      responses:
        '200': {description: the job, content: {application/json: {schema: {$ref: '#/components/schemas/Job'}}}}
        '404': {description: unknown job, content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
    delete:
      summary: Cancel (a running campaign stops after its current trials; finished trials are kept)
      responses:
        '200': {description: was queued, now cancelled, content: {application/json: {schema: {$ref: '#/components/schemas/Job'}}}}
        '202': {description: running; cancelling, content: {application/json: {schema: {$ref: '#/components/schemas/Job'}}}}
        '404': {description: unknown job, content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
        '409': {description: already finished, content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
  /v1/jobs/{id}/result:
    parameters: [{name: id, in: path, required: true, schema: {type: string}}]
    get:
      summary: 'The job''s files: campaign trials.csv, manifest.json; map model.json, maps.tif (8 bands N..NW), maps.png; plan path.geojson, path.csv; settle poses.tif (7 bands per heading), poses.csv'
      responses:
        '200': {description: listing, content: {application/json: {schema: {type: object, properties: {id: {type: string}, kind: {type: string}, files: {type: array, items: {type: object, properties: {name: {type: string}, bytes: {type: integer}, url: {type: string}}}}}}}}}
        '409': {description: not done, content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
  /v1/jobs/{id}/result/{name}:
    parameters:
      - {name: id, in: path, required: true, schema: {type: string}}
      - {name: name, in: path, required: true, schema: {type: string}}
    get:
      summary: One result file (content type by extension)
      responses:
        '200': {description: the file}
        '404': {description: no such file for this kind of job, content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
        '409': {description: not done, content: {application/json: {schema: {$ref: '#/components/schemas/Error'}}}}
