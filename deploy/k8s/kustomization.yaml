# deploy/k8s/kustomization.yaml - everything for a cluster in one apply:
#   kubectl create namespace understory
#   kubectl -n understory create configmap understory-nginx \
#       --from-file=nginx.conf.template=deploy/nginx.conf      (for proxy.yaml)
#   kubectl apply -k deploy/k8s
# Targets the Kubernetes 1.34 API (tests/deploy/k8s_schema.mjs validates
# every object against its schemas).
# Image: build deploy/Dockerfile and push it; change `images` below (or
# `kustomize edit set image understory=REGISTRY/understory:TAG`).
apiVersion: kustomize.config.k8s.io/v1beta1
kind: Kustomization
namespace: understory
labels:
  - pairs:
      app.kubernetes.io/part-of: understory
    includeSelectors: false
resources:
  - configmap.yaml
  - deployment.yaml
  - service.yaml
  - hpa.yaml
  - pdb.yaml
  - redis.yaml
  - proxy.yaml
images:
  - name: understory
    newName: understory
    newTag: latest
